"""Making data in the world: exploration episodes (the training datasets), single-object crops for
the autoencoder, and the fixed held-out test sets with the data's floor."""
