// Runs first, in <head>: records script errors, console.error and every content-security-policy
// violation (an injected script or handler that the policy blocked) for the self-check (page.js).
window.__errors=[];window.__blocked=[];window.addEventListener('error',function(e){window.__errors.push(String(e.message))});
document.addEventListener('securitypolicyviolation',function(e){window.__blocked.push(e.violatedDirective+' '+(e.blockedURI||'inline')+' '+(e.sample||''))});
(function(){var ce=console.error;console.error=function(){window.__errors.push(Array.prototype.join.call(arguments,' '));ce.apply(console,arguments)}})();
