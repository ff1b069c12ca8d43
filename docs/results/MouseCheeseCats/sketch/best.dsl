(if (< constant (distance self cheese)) (go (maxDirection (rundist #0 Cat))) (go (to cheese)))
