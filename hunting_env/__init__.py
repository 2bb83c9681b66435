"""hunting_env."""
