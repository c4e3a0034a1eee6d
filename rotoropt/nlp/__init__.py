"""The simultaneous-analysis-and-design NLP: specifications and the one parametric SAND builder."""
