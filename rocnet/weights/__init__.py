"""The pretrained weights that ship with the package (see docs/model-card.md)."""
