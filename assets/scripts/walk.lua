-- Moves its entity with the keyboard: W/S along -Z/+Z, A/D along -X/+X, Space up, Shift down.
-- Parameter: speed (metres per second, default 2).

local speed = params.speed or 2

function update(dt)
  local dx, dy, dz = 0, 0, 0
  if input.key_down("w") then dz = dz - 1 end
  if input.key_down("s") then dz = dz + 1 end
  if input.key_down("a") then dx = dx - 1 end
  if input.key_down("d") then dx = dx + 1 end
  if input.key_down("space") then dy = dy + 1 end
  if input.key_down("shift") then dy = dy - 1 end
  if dx ~= 0 or dy ~= 0 or dz ~= 0 then
    entity:translate(dx * speed * dt, dy * speed * dt, dz * speed * dt)
  end
end
