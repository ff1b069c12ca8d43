(if (< constant (distance self cheese)) (if n (go (dir cat)) (go (maxDirection (rundist #0 Cat)))) (goto cheese))
