"""The depth network: model, inputs, checkpoints, training and tiled inference."""
