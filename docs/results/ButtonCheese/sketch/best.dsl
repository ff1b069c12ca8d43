(if n (go (left (dir self))) (if (< (distance self cheese) constant) (goto cheese) (goto button)))
