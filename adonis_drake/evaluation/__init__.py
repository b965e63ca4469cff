"""The evaluation: pure metrics (jerk, bounds, DJ, LDLJ, SPARC), goals and clearance, the tables."""
