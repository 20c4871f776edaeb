"""Perception: from camera images of fiducial markers to configurations that admit uncertainty."""
