(if targetAhead use (goto ball))
