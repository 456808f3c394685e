# db tests
