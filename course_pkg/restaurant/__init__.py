"""Chapter restaurant (paper 6)."""
