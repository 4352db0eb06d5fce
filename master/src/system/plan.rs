//! The evaluation plan of one macro step: outputs read and inputs set in dependency order
//! (see the module documentation of [`crate::system`]), and the refusal of an algebraic loop.

use std::collections::{BTreeSet, HashMap};

use crate::describe::UnitInfo;
use crate::error::{Error, Result};

/// One step of the per-macro-step evaluation plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// Read output `variable` (an index into the unit's variables) of `instance`.
    Get { instance: usize, variable: usize },
    /// Set the input at the end of connection `connection` from its source's last value.
    Set { connection: usize },
}

/// A connection resolved to (instance, variable index) pairs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Link {
    pub from: (usize, usize),
    pub to: (usize, usize),
}

/// Orders outputs and inputs for one macro step (see the module documentation).
/// `units[i]` is the description and name of instance `i`.
pub fn plan(units: &[(&str, &UnitInfo)], links: &[Link]) -> Result<Vec<Action>> {
    // Nodes: the distinct outputs that feed a connection.
    let mut nodes: Vec<(usize, usize)> = links.iter().map(|l| l.from).collect();
    nodes.sort_unstable();
    nodes.dedup();
    let node_of: HashMap<(usize, usize), usize> =
        nodes.iter().enumerate().map(|(i, &n)| (n, i)).collect();
    let into: HashMap<(usize, usize), usize> =
        links.iter().enumerate().map(|(c, l)| (l.to, c)).collect();

    // For each node, the connections whose inputs it depends on directly.
    let feeding: Vec<Vec<usize>> = nodes
        .iter()
        .map(|&(instance, output)| {
            units[instance]
                .1
                .feedthrough_inputs(output)
                .into_iter()
                .filter_map(|input| into.get(&(instance, input)).copied())
                .collect()
        })
        .collect();
    let mut predecessors: Vec<Vec<usize>> = vec![Vec::new(); nodes.len()];
    let mut successors: Vec<Vec<usize>> = vec![Vec::new(); nodes.len()];
    for (node, connections) in feeding.iter().enumerate() {
        for &c in connections {
            let source = node_of[&links[c].from];
            predecessors[node].push(source);
            successors[source].push(node);
        }
    }

    // Kahn's algorithm; ready nodes taken in (instance, variable) order so one unit's calls group.
    let mut missing: Vec<usize> = predecessors.iter().map(Vec::len).collect();
    let mut ready: BTreeSet<(usize, usize)> = nodes
        .iter()
        .enumerate()
        .filter(|(i, _)| missing[*i] == 0)
        .map(|(_, &n)| n)
        .collect();
    let mut order = Vec::with_capacity(nodes.len());
    while let Some(next) = ready.pop_first() {
        let node = node_of[&next];
        order.push(node);
        for &s in &successors[node] {
            missing[s] -= 1;
            if missing[s] == 0 {
                ready.insert(nodes[s]);
            }
        }
    }
    if order.len() < nodes.len() {
        return Err(Error::AlgebraicLoop(describe_cycle(
            units,
            &nodes,
            &predecessors,
            &missing,
        )));
    }

    let mut actions = Vec::new();
    let mut set = vec![false; links.len()];
    for node in order {
        for &c in &feeding[node] {
            if !set[c] {
                set[c] = true;
                actions.push(Action::Set { connection: c });
            }
        }
        let (instance, variable) = nodes[node];
        actions.push(Action::Get { instance, variable });
    }
    for (c, done) in set.iter().enumerate() {
        if !done {
            actions.push(Action::Set { connection: c });
        }
    }
    Ok(actions)
}

/// Names the outputs around one cycle, starting and ending at the same one.
fn describe_cycle(
    units: &[(&str, &UnitInfo)],
    nodes: &[(usize, usize)],
    predecessors: &[Vec<usize>],
    missing: &[usize],
) -> Vec<String> {
    let name = |node: usize| {
        let (instance, variable) = nodes[node];
        let (unit_name, info) = units[instance];
        format!("{unit_name}.{}", info.variables[variable].name)
    };
    // Walk back through unresolved predecessors until a node repeats: that closes a cycle.
    let Some(start) = (0..nodes.len()).find(|&n| missing[n] > 0) else {
        return Vec::new();
    };
    let mut path = vec![start];
    let mut seen = HashMap::from([(start, 0usize)]);
    let mut current = start;
    loop {
        let next = predecessors[current]
            .iter()
            .copied()
            .find(|&p| missing[p] > 0)
            .expect("an unresolved node has an unresolved predecessor");
        if let Some(&at) = seen.get(&next) {
            let mut cycle: Vec<String> = path[at..].iter().rev().map(|&n| name(n)).collect();
            cycle.insert(0, name(next));
            return cycle;
        }
        seen.insert(next, path.len());
        path.push(next);
        current = next;
    }
}

/// The plan's actions in dependency levels: reads that need no write first, then every write
/// whose output has been read, then every read whose feedthrough inputs have all been written,
/// and so on; within a level, in plan order. Each read still comes after every write its output
/// depends on (the declared dependencies the plan itself is built from) and each write after
/// the read of its source, but the calls of one unit in a level sit together and can be
/// batched: a controller's three joints' inputs go in one fmi2SetReal, not three.
pub(super) fn schedule(units: &[&UnitInfo], links: &[Link], actions: &[Action]) -> Vec<Action> {
    let mut level_of_get: HashMap<(usize, usize), usize> = HashMap::new();
    let mut level_of_set: HashMap<usize, usize> = HashMap::new();
    let into: HashMap<(usize, usize), usize> =
        links.iter().enumerate().map(|(c, l)| (l.to, c)).collect();
    // The plan is a topological order, so every level a step needs is known when it is reached.
    let mut levelled: Vec<(usize, usize, Action)> = actions
        .iter()
        .enumerate()
        .map(|(position, action)| {
            let level = match *action {
                Action::Get { instance, variable } => {
                    let level = units[instance]
                        .feedthrough_inputs(variable)
                        .into_iter()
                        .filter_map(|input| into.get(&(instance, input)))
                        .filter_map(|c| level_of_set.get(c))
                        .map(|l| l + 1)
                        .max()
                        .unwrap_or(0);
                    level_of_get.insert((instance, variable), level);
                    level
                }
                Action::Set { connection } => {
                    let level = level_of_get
                        .get(&links[connection].from)
                        .map_or(0, |l| l + 1);
                    level_of_set.insert(connection, level);
                    level
                }
            };
            (level, position, *action)
        })
        .collect();
    levelled.sort_unstable_by_key(|&(level, position, _)| (level, position));
    levelled.into_iter().map(|(_, _, action)| action).collect()
}
