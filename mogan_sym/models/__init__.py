"""Learned models: the single-object autoencoder, compound graphs, MOGAN and its baselines.

Only this package and the learned oracle import torch_geometric.
"""
