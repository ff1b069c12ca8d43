(goto button)
