# relay-db
