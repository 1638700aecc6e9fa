"""Reproduction of the paper's figures and tables from one grid of train runs."""
