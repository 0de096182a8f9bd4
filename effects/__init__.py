"""The talk's techniques as runnable effects. One module per effect; each registers an `Effect` (effects.base)."""
