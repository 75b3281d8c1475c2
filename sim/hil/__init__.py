"""Hardware in the loop: the FLIR PTU driver and emulator, camera sources, capture, env backend."""
