"""Monte Carlo campaigns: the real flight-software cores flown in-process against the world."""
