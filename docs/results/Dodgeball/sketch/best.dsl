(if (== none ball) (if (and targetAhead (< (distance self target) 2)) use (go (+ (to target) (dir target)))) (go (to ball)))
