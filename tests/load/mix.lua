-- wrk script: each request is a random line of $SHYWAY_LOAD_PATHS ("METHOD PATH" per line;
-- an endpoint's weight is how many lines it has). Counts statuses per thread, sums them
-- in done() and writes them as JSON to $SHYWAY_LOAD_OUT.
local paths = {}
local file = assert(io.open(os.getenv("SHYWAY_LOAD_PATHS"), "r"))
for line in file:lines() do
  local method, path = line:match("^(%u+)%s+(%S+)$")
  if method then paths[#paths + 1] = { method, path } end
end
file:close()
assert(#paths > 0, "no request paths")

local threads = {}
local counter = 0

function setup(thread)
  counter = counter + 1
  thread:set("id", counter)
  threads[#threads + 1] = thread
end

function init(args)
  math.randomseed(12345 + id)
  statuses = {}
  requests = {}
  for i, p in ipairs(paths) do
    requests[i] = wrk.format(p[1], p[2], { ["Accept-Encoding"] = "gzip" })
  end
end

function request()
  return requests[math.random(#requests)]
end

function response(status, headers, body)
  statuses[status] = (statuses[status] or 0) + 1
end

function done(summary, latency, requests)
  local total = {}
  for _, t in ipairs(threads) do
    for code, n in pairs(t:get("statuses")) do
      total[code] = (total[code] or 0) + n
    end
  end
  local parts = {}
  for code, n in pairs(total) do parts[#parts + 1] = string.format('"%d": %d', code, n) end
  local out = assert(io.open(os.getenv("SHYWAY_LOAD_OUT"), "w"))
  out:write(string.format(
    '{"requests": %d, "duration_s": %.3f, "errors": {"connect": %d, "read": %d, "write": %d, "status": %d, "timeout": %d}, ' ..
    '"latency_ms": {"mean": %.3f, "p50": %.3f, "p90": %.3f, "p99": %.3f, "p999": %.3f, "max": %.3f}, "statuses": {%s}}\n',
    summary.requests, summary.duration / 1e6,
    summary.errors.connect, summary.errors.read, summary.errors.write, summary.errors.status, summary.errors.timeout,
    latency.mean / 1e3, latency:percentile(50) / 1e3, latency:percentile(90) / 1e3,
    latency:percentile(99) / 1e3, latency:percentile(99.9) / 1e3, latency.max / 1e3,
    table.concat(parts, ", ")))
  out:close()
end
