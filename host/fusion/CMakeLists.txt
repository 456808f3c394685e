# Filled in by the host/fusion work.
