"""visiwalk: vision-aware reactive walking for humanoid robots (root package)."""
