(go (right (dir self)))
