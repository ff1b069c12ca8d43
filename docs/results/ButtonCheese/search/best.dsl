(if (== none cheese) (goto button) (goto cheese))
