# io library: filled in by the io work
