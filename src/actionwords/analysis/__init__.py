"""What is computed from run folders' files and episode records alone: no physics, no training."""
