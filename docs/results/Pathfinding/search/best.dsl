(go (dir self))
