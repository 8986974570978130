# No logger (metrics.json and checkpoints are still written).
{}
