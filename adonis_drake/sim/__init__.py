"""The simulation: scenarios, diagram builders, the run loop with its monitor, playback."""
