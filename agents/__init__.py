"""panonav agents (policies closing the loop) and the command-line interface."""
