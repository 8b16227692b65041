"""What every node shares: the node base and fast loop, the CDR wire codec, message <-> core conversions, QoS
profiles and the interface table (the one home of topic names and types)."""
