"""Harnesses that drive several services at once: the thesis experiments and the randomised fetch trials."""
