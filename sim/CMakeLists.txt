# sim library
