"""The peers of FAGL and the reference methods (random, oracle), one module each."""
