"""Post-processing and on-line measurements: energies, collisions."""
