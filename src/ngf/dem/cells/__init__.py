"""Shear cells: geometry, walls, initial state, measurement set-up."""
