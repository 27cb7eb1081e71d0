-- Moves its entity around a horizontal circle, starting where the entity was placed (so the
-- first frame looks like the scene file's). Parameters: radius (metres, default 0.6) and speed
-- (radians per second, default 0.8). The state lives in globals, which a hot reload keeps:
-- edit the speed below while `coal view --script demo.lua` runs and the lamp carries on from
-- where it is.

function start()
  radius = params.radius or 0.6
  speed = params.speed or 0.8
  local x, y, z = entity:position()
  centre_x, centre_y, centre_z = x - radius, y, z
  angle = 0
end

function update(dt)
  angle = angle + speed * dt
  entity:set_position(centre_x + radius * math.cos(angle), centre_y, centre_z + radius * math.sin(angle))
end
