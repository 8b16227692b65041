"""`magsat reconcile`: the model fitted jointly to the seed's flight observations (ROS-free; docs/RECONCILE.md)."""
