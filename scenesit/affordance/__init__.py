"""affordance stage."""
