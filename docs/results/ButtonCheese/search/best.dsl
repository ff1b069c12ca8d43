(go dir)
