(if (< (rundist (to button) Cat) (x2 (distance self button))) (go (maxDirection (* (rundist #0 Cat) (alignment #0 (from cat))))) (if n (go (from button)) (goto button)))
