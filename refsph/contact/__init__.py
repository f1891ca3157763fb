"""Contact-line stages (paper section 3): boundary particles, triple points, contact-angle measurement."""
