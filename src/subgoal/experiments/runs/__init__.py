"""One run: its directory and lock, checkpoints, the training loop, evaluation and the final test."""
