"""`pepper-imitate benchmark`: strategies x seeds x class orders, one teaching run each, tabulated."""
