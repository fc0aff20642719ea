# Package consumer test: see test below.
