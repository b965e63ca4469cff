"""The reporting: Figure 3 beside the paper, the claims, the summaries, the plots."""
