(if empty (goto sweet) (if (< (distance child sweet) (distance child self)) use (go (- (right (to sweet)) (to sweet)))))
