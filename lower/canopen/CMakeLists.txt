# Filled in by the lower/canopen work.
