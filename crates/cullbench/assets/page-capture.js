// Runs first, in <head>: records script errors and console.error for the self-check (page.js).
window.__errors=[];window.addEventListener('error',function(e){window.__errors.push(String(e.message))});
(function(){var ce=console.error;console.error=function(){window.__errors.push(Array.prototype.join.call(arguments,' '));ce.apply(console,arguments)}})();
