# CAN transports: SocketCAN and SLCAN behind relay::can::CanTransport.
