(go (maxDirection (* (rundist #0 Cat) (alignment #0 (from cat)))))
