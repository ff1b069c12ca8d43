(if empty (go (right (dir child))) use)
