"""Results folder -> leaderboard (rliable statistics, rich table, exports)."""
