(goto cheese)
