"""Simulation: the MuJoCo simulator, the safety layer, execution of planar motions, rendering."""
