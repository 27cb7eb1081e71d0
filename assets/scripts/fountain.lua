-- Spawns a small cube above its entity every `interval` seconds (default 0.5), lets it fall, and
-- despawns it when it reaches the ground: spawning and despawning from update(dt), which the
-- engine applies at the end of the frame like any system's edits.

local interval = params.interval or 0.5
local cube = assets.cube()
local material = assets.material { base_color = { 0.9, 0.7, 0.2 }, roughness = 0.4 }
local drops = {}
local wait = 0

function update(dt)
  wait = wait - dt
  if wait <= 0 then
    wait = interval
    local x, y, z = entity:position()
    local drop = scene.spawn {
      name = "Drop",
      transform = { translation = { x, y, z }, scale = { 0.1, 0.1, 0.1 } },
      render = { model = cube, material = material },
    }
    drops[drop] = 0
  end
  for drop, speed in pairs(drops) do
    speed = speed + 9.81 * dt
    drop:translate(0, -speed * dt, 0)
    local _, y = drop:position()
    if y <= 0.05 then
      drop:despawn()
      drops[drop] = nil
    else
      drops[drop] = speed
    end
  end
end
