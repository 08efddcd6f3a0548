"""The learning stage: policies and updates, training, transfer, experiments, metrics and plots."""
