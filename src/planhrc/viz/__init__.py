"""Pictures: storyboards of configurations along a plan (the paper's Figures 12–14)."""
