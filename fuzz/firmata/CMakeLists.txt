# Fuzz targets of this area: see fuzz/CMakeLists.txt for relay_fuzz_target().
# The arm's Firmata serial line: both stream decoders of the codec (board -> host as the board
# client reads it, host -> board as the simulated board reads it) with the encode round trip,
# and the simulated UNO's handling of whatever a host sends.
relay_fuzz_target(firmata_stream SOURCES firmata_stream_fuzz.cpp LIBS relay::firmata)
relay_fuzz_target(sim_uno_board SOURCES sim_uno_board_fuzz.cpp LIBS relay::sim_firmata)
