# Filled in by the host/perception work.
