# owned by the sim work
