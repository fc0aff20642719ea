# Examples are built against the library as a consumer would (see examples/README.md).
