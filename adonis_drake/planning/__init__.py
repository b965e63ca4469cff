"""Planning: key postures -> timed knots -> splines (joint torque); goal positions in the world."""
