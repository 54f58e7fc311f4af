"""The exploration dataset: its on-disk format, writing shards, reading points."""

from mogan_sym.data.format import DataPoint, Dataset, EpisodeRecord, load_dataset

__all__ = ["DataPoint", "Dataset", "EpisodeRecord", "load_dataset"]
