# Filled in by the shared/mecanum work.
