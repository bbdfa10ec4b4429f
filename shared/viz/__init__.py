"""What services share to be seen in Foxglove: the simulator's clock as the other services learn it."""
