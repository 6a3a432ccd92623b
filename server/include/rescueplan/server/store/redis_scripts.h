// The Lua scripts of RedisSessionStore. Each runs atomically inside Redis, so a check and the
// change it guards (the generation check and the commit, the session limit and the insert, the
// memory limit and the new map set) can never interleave with another replica's.
//
// Keys, under a prefix P (ARGV[1], "rp:" by default):
//   P s:<id>  hash: head (codec record), maps (bit-packed map set, absent when none), belief (the
//             mission belief's codec record, absent when none), gen (map set generation), bgen
//             (belief generation; absent reads as 0), exp
//             (absolute expiry, Unix ms), ttl (ms), tenant; a Redis expiry of ttl, renewed on
//             each touch
//   P ids     sorted set of every session id, all scores 0 (the session count, pruning)
//   P t:<tenant>  sorted set of the tenant's session ids, all scores 0: lexicographic order for
//             paging ListSessions
//   P tenant  hash id -> tenant, P bytes  hash id -> MapSet::MemoryBytes of its map set (both
//             outlive an expired session key, so the indexes and the total can be corrected
//             when the key is gone)
//   P total   the sum of P bytes
// Every script but Sweep takes the caller's tenant as ARGV[2]; another tenant's session answers
// exactly as an unknown id (code 1), untouched.
// Times come from the caller (ARGV), so tests can drive them; Redis' own expiry removes keys
// nobody touched for ttl, and `prune` then drops them from the index and the total.
//
// Results are arrays whose first element is a code: 0 ok, 1 unknown, 2 expired, 3 generation
// moved, 4 memory limit, 5 session limit, 6 id collision, 7 the tenant's session quota, 8 the
// tenant's memory quota, 9 too late.
//
// The scripts that change a session (Create, Commit, Delete) take a deadline as their last
// argument, in Redis' clock (TIME, microseconds; '' for none): one that Redis begins after it
// changes nothing and answers {9}. The caller gave up on the command by then (its reply wait timed
// out), so a Redis that was stalled does not make a change later that its caller was told failed.
//
// Thread-safety: constants.
#pragma once

namespace rescueplan::server::redis_lua {

// Helpers prepended to every script.
inline constexpr const char* kPrelude = R"lua(
local P = ARGV[1]
-- Whether Redis' clock passed `deadline` (microseconds; '' or nil: no deadline).
local function late(deadline)
  if deadline == nil or deadline == '' then return false end
  local t = redis.call('TIME')
  return tonumber(t[1]) * 1000000 + tonumber(t[2]) > tonumber(deadline)
end
local function drop(id)
  redis.call('DEL', P .. 's:' .. id)
  redis.call('ZREM', P .. 'ids', id)
  local t = redis.call('HGET', P .. 'tenant', id)
  if t then
    redis.call('ZREM', P .. 't:' .. t, id)
    redis.call('HDEL', P .. 'tenant', id)
  end
  local b = redis.call('HGET', P .. 'bytes', id)
  if b then
    redis.call('HDEL', P .. 'bytes', id)
    redis.call('DECRBY', P .. 'total', b)
  end
end
-- Drops the session when its key is gone or its expiry passed; true when it did.
local function dead(id, now)
  local exp = redis.call('HGET', P .. 's:' .. id, 'exp')
  if exp and tonumber(exp) > now then return false end
  drop(id)
  return true
end
local function prune(now)
  local n = 0
  for _, id in ipairs(redis.call('ZRANGE', P .. 'ids', 0, -1)) do
    if dead(id, now) then n = n + 1 end
  end
  return n
end
-- For a session key that is gone: 2 expired (the caller's id is still indexed: it existed and
-- nobody deleted it), else 1 unknown.
local function gone(id, now, tenant)
  local owner = redis.call('HGET', P .. 'tenant', id)
  dead(id, now)
  if owner == tenant then return 2 end
  return 1
end
local function total() return tonumber(redis.call('GET', P .. 'total') or '0') end
-- The bytes of tenant T's live sessions but `except` (pruning its dead ones).
local function tenant_bytes(T, except, now)
  local held = 0
  for _, sid in ipairs(redis.call('ZRANGE', P .. 't:' .. T, 0, -1)) do
    if sid ~= except and not dead(sid, now) then
      held = held + tonumber(redis.call('HGET', P .. 'bytes', sid) or '0')
    end
  end
  return held
end
)lua";

// ARGV: P, tenant, id, head, now, ttl_ms, max_sessions, the tenant's most sessions (0: no quota),
// deadline.  -> {0, exp} | {5, count} | {6} | {7, the tenant's count} | {9}
inline constexpr const char* kCreate = R"lua(
if late(ARGV[9]) then return {9} end
local T, id, head = ARGV[2], ARGV[3], ARGV[4]
local now, ttl, max = tonumber(ARGV[5]), tonumber(ARGV[6]), tonumber(ARGV[7])
local quota = tonumber(ARGV[8])
if quota > 0 then
  local tk = P .. 't:' .. T
  if redis.call('ZCARD', tk) >= quota then
    for _, sid in ipairs(redis.call('ZRANGE', tk, 0, -1)) do dead(sid, now) end
  end
  local held = redis.call('ZCARD', tk)
  if held >= quota then return {7, held} end
end
if redis.call('ZCARD', P .. 'ids') >= max then prune(now) end
local count = redis.call('ZCARD', P .. 'ids')
if count >= max then return {5, count} end
local k = P .. 's:' .. id
if redis.call('EXISTS', k) == 1 or redis.call('ZSCORE', P .. 'ids', id) then return {6} end
local exp = now + ttl
redis.call('HSET', k, 'head', head, 'gen', 0, 'exp', exp, 'ttl', ttl, 'tenant', T)
redis.call('PEXPIRE', k, ttl)
redis.call('ZADD', P .. 'ids', 0, id)
redis.call('ZADD', P .. 't:' .. T, 0, id)
redis.call('HSET', P .. 'tenant', id, T)
redis.call('HSET', P .. 'bytes', id, 0)
return {0, exp}
)lua";

// ARGV: P, tenant, id, now, cached generation ('' for none), touch (1 or 0), cached belief
// generation ('' for none).
// -> {0, head, gen, exp, maps or nil (nil also when gen equals the cached one), map bytes,
//    belief or nil (nil also when bgen equals the cached one), bgen} | {1} | {2}
inline constexpr const char* kGet = R"lua(
local T, id, now, cached, touch = ARGV[2], ARGV[3], tonumber(ARGV[4]), ARGV[5], ARGV[6] == '1'
local bcached = ARGV[7]
local k = P .. 's:' .. id
local v = redis.call('HMGET', k, 'head', 'gen', 'exp', 'ttl', 'tenant', 'bgen')
if not v[1] then return {gone(id, now, T)} end
if v[5] ~= T then return {1} end
if tonumber(v[3]) <= now then drop(id) return {2} end
local exp = tonumber(v[3])
if touch then
  exp = now + tonumber(v[4])
  redis.call('HSET', k, 'exp', exp)
  redis.call('PEXPIRE', k, v[4])
end
local maps = false
if v[2] ~= cached and v[2] ~= '0' then maps = redis.call('HGET', k, 'maps') end
local bgen = v[6] or '0'
local belief = false
if bgen ~= bcached then belief = redis.call('HGET', k, 'belief') end
return {0, v[1], v[2], exp, maps, tonumber(redis.call('HGET', P .. 'bytes', id) or '0'), belief,
        bgen}
)lua";

// ARGV: P, tenant, id, now, expected gen, expected bgen, head, what ('maps': a new map set, gen
// + 1; 'belief': the map set stays), maps ('' for none), belief ('' for none), bytes of the
// session (map set and belief), max bytes, the tenant's most bytes (0: no quota), deadline.
// Either way bgen + 1.
// -> {0, gen, exp} | {1} | {2} | {3, gen} | {4, bytes held by the other sessions}
//    | {8, bytes held by the tenant's other sessions} | {9}
inline constexpr const char* kCommit = R"lua(
if late(ARGV[14]) then return {9} end
local T, id, now, expected, ebgen = ARGV[2], ARGV[3], tonumber(ARGV[4]), ARGV[5], ARGV[6]
local head, what, maps, belief = ARGV[7], ARGV[8], ARGV[9], ARGV[10]
local bytes, max, quota = tonumber(ARGV[11]), tonumber(ARGV[12]), tonumber(ARGV[13])
local k = P .. 's:' .. id
local v = redis.call('HMGET', k, 'gen', 'exp', 'ttl', 'tenant', 'bgen')
if not v[1] then return {gone(id, now, T)} end
if v[4] ~= T then return {1} end
if tonumber(v[2]) <= now then drop(id) return {2} end
if v[1] ~= expected or (v[5] or '0') ~= ebgen then return {3, v[1]} end
if quota > 0 then
  local held = tenant_bytes(T, id, now)
  if held + bytes > quota then return {8, held} end
end
local old = tonumber(redis.call('HGET', P .. 'bytes', id) or '0')
if total() - old + bytes > max then prune(now) end
if total() - old + bytes > max then return {4, total() - old} end
local gen = tonumber(v[1])
if what == 'maps' then gen = gen + 1 end
local exp = now + tonumber(v[3])
redis.call('HSET', k, 'head', head, 'gen', gen, 'exp', exp, 'bgen', tonumber(v[5] or '0') + 1)
if what == 'maps' then
  if maps == '' then redis.call('HDEL', k, 'maps') else redis.call('HSET', k, 'maps', maps) end
end
if belief == '' then redis.call('HDEL', k, 'belief') else redis.call('HSET', k, 'belief', belief) end
redis.call('PEXPIRE', k, v[3])
redis.call('HSET', P .. 'bytes', id, bytes)
redis.call('INCRBY', P .. 'total', bytes - old)
return {0, gen, exp}
)lua";

// ARGV: P, tenant, id, now, deadline.  -> {0} | {1} | {2} | {9}
inline constexpr const char* kDelete = R"lua(
if late(ARGV[5]) then return {9} end
local T, id, now = ARGV[2], ARGV[3], tonumber(ARGV[4])
local v = redis.call('HMGET', P .. 's:' .. id, 'exp', 'tenant')
local exp = v[1]
if not exp then return {gone(id, now, T)} end
if v[2] ~= T then return {1} end
drop(id)
if tonumber(exp) <= now then return {2} end
return {0}
)lua";

// ARGV: P, tenant, after ('' for the start), limit, now.
// -> {more (0/1), id, head, gen, exp, bgen, id, head, gen, exp, bgen, ...} of up to `limit` live
// sessions of the tenant.
inline constexpr const char* kList = R"lua(
local T, after, limit, now = ARGV[2], ARGV[3], tonumber(ARGV[4]), tonumber(ARGV[5])
local out, found = {0}, 0
local from = '-'
if after ~= '' then from = '(' .. after end
while found <= limit do
  local ids = redis.call('ZRANGEBYLEX', P .. 't:' .. T, from, '+', 'LIMIT', 0, limit + 1)
  if #ids == 0 then break end
  for _, id in ipairs(ids) do
    if not dead(id, now) then
      found = found + 1
      if found > limit then out[1] = 1 break end
      local v = redis.call('HMGET', P .. 's:' .. id, 'head', 'gen', 'exp', 'bgen')
      table.insert(out, id)
      table.insert(out, v[1])
      table.insert(out, v[2])
      table.insert(out, tonumber(v[3]))
      table.insert(out, v[4] or '0')
    end
  end
  from = '(' .. ids[#ids]
end
return out
)lua";

// ARGV: P, now.  -> number of sessions dropped
inline constexpr const char* kSweep = R"lua(
return prune(tonumber(ARGV[2]))
)lua";

// ARGV: P, now.  -> {live sessions, total map bytes}
inline constexpr const char* kStats = R"lua(
prune(tonumber(ARGV[2]))
return {redis.call('ZCARD', P .. 'ids'), total()}
)lua";

}  // namespace rescueplan::server::redis_lua
