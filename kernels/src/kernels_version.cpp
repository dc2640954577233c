namespace umbra::kernels { int version() { return 1; } }
