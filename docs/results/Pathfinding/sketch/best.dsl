(if s (goto goal) (if (< (raydist (dir self)) 0.5) (go (left (dir self))) (go (maxDirection (* (raydist #0) (alignment #0 (to goal)))))))
