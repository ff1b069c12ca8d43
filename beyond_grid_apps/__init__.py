"""Applications on top of the engine and the search: the HTML replay viewer
(`beyond_grid_apps.replay`, its page's HTML, style and script as package
data) and the PPO baseline trainer (`beyond_grid_apps.ppo`). Nothing below
imports them."""
