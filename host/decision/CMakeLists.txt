# Filled in by the host/decision work.
