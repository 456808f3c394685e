# Filled in by the host/laser work.
